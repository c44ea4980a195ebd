#version 330 core

in vec3 viewPos;

uniform vec3 color;       // c_d
uniform vec3 lightColor;  // E_L

out vec4 fragColor;

const float PI = 3.14159265358979;

void main()
{
    // flat shading: face normal from the screen-space derivatives of the position.
    // x goes right, y goes up on screen, so for a front face this points at the camera
    vec3 n = normalize(cross(dFdx(viewPos), dFdy(viewPos)));
    vec3 l = normalize(-viewPos);  // light = camera = origin of view space
    fragColor = vec4(color / PI * lightColor * max(dot(n, l), 0.0), 1.0);
}
