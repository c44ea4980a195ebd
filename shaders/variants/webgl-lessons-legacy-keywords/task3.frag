#version 330
varying vec3 vTransformedNormal;
varying vec4 vPosition;
uniform vec3 uPointLightingLocation;
uniform vec3 uPointLightingColor;
void main(void) {
    vec3 lightDirection = normalize(uPointLightingLocation - vPosition.xyz);
    float w = max(dot(normalize(vTransformedNormal), lightDirection), 0.0);
    gl_FragColor = vec4(vec3(0.8, 0.8, 0.8) / 3.14159 * uPointLightingColor * w, 1.0);
}
