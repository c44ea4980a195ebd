// fragment shader -- #version is added by the framework

in vec3 p_eye;
in vec3 n_eye;

layout(location = 0) out vec4 color;

void main()
{
    const float pi = 3.14159265358979;
    vec3 c_d = vec3(0.2, 0.6, 0.9);
    vec3 E_L = vec3(2.0);
    vec3 n = normalize(n_eye);
    vec3 l = normalize(-p_eye);   // light at the camera, i.e. the eye-space origin
    color = vec4(c_d / pi * E_L * max(dot(n, l), 0.0), 1.0);
}
