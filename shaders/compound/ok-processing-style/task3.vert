#version 330 core

// lighting shader, Processing conventions (PShader)
uniform mat4 transform;      // projection * modelview
uniform mat4 modelview;
uniform mat3 normalMatrix;   // inverse transpose of modelview: eye space
uniform vec4 lightPosition;  // eye space

in vec4 position;
in vec4 color;
in vec3 normal;

out vec4 vertColor;
out vec3 ecNormal;
out vec3 lightDir;

void main() {
  gl_Position = transform * position;
  vec3 ecPosition = vec3(modelview * position);

  ecNormal = normalize(normalMatrix * normal);
  lightDir = normalize(lightPosition.xyz - ecPosition);
  vertColor = color;
}
