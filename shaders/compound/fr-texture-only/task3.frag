#version 330 core

in vec3 worldPos;
in vec3 worldNormal;
in vec2 uv;

uniform sampler2D tex;
uniform vec3 lightPos;

out vec4 fragColor;

void main()
{
    // TODO: lighting
    fragColor = vec4(texture(tex, uv).rgb, 1.0);
}
