#version 330 core

// Aufgabe 3: Objekt -> Welt (Modellmatrix) -> Kamera (Ansichtsmatrix) -> Clip (Projektionsmatrix)

in vec3 position;
in vec3 normale;

uniform mat4 uModell;
uniform mat4 uAnsicht;
uniform mat4 uProjektion;

out vec3 weltPosition;
out vec3 weltNormale;

void main()
{
    vec4 p = uModell * vec4(position, 1.0);
    weltPosition = p.xyz;
    // Normalen mit der Inversen der Transponierten der Modellmatrix
    weltNormale = transpose(inverse(mat3(uModell))) * normale;
    gl_Position = uProjektion * uAnsicht * p;
}
