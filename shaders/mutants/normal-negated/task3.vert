#version 330 core
// Lighthouse3D style: the normal matrix is built by hand, but the cross product that the
// student used to "fix" the winding of one solid flips every normal: -(M^-T n).
in vec3 in_position;
in vec3 in_normal;

uniform mat4 modelMatrix;
uniform mat4 viewMatrix;
uniform mat4 projMatrix;

out vec3 v_worldPos;
out vec3 v_worldNormal;

void main()
{
    vec4 world = modelMatrix * vec4(in_position, 1.0);
    v_worldPos = world.xyz;
    mat3 normalMatrix = transpose(inverse(mat3(modelMatrix)));
    v_worldNormal = -(normalMatrix * in_normal);  // points into the object
    gl_Position = projMatrix * viewMatrix * world;
}
