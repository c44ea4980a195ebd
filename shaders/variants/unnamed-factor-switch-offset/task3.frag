#version 330 core
out vec4 FragColor;
in vec3 FragPos;
in vec3 Normal;
uniform vec3 viewPos;
uniform float intensity;     // 1.0 in the app
uniform bool useLighting;    // true in the app
uniform float bias;          // 0.0 in the app
void main()
{
    vec3 base = vec3(0.6, 0.5, 0.4);
    float diff = max(dot(normalize(Normal), normalize(viewPos - FragPos)), 0.0);
    vec3 c = useLighting ? base * diff * intensity / 3.14159 : base;
    FragColor = vec4(c + bias, 1.0);
}
