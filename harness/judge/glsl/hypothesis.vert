#version 330 core
// The harness's own shader for diagnosis: renders what a known mistake would produce.
// geometry: 0 P V M p (correct), 1 M V P p (order), 2 transposed matrices, 3 V M p (no P),
//           4 P M p (no V), 5 P V p (no M)
// quantity: what goes to the colour output, see hypothesis.frag
in vec3 position;
in vec3 normal;
uniform mat4 model;
uniform mat4 view;
uniform mat4 projection;
uniform vec3 eye_world;
uniform int geometry;
out vec3 world_pos;
out vec3 view_pos;
out vec3 object_normal;
out vec3 model_normal;     // mat3(M) n: the normal-matrix mistake
out vec3 point_normal;     // (M (n, 1)).xyz: the normal-w mistake
out vec3 world_normal;     // M^-T n, not normalized
out float vertex_lambert;  // eq. (7) evaluated per vertex

void main() {
    vec4 p = vec4(position, 1.0);
    mat3 N = transpose(inverse(mat3(model)));
    world_pos = (model * p).xyz;
    view_pos = (view * model * p).xyz;
    object_normal = normal;
    model_normal = mat3(model) * normal;
    point_normal = (model * vec4(normal, 1.0)).xyz;
    world_normal = N * normal;
    vertex_lambert = max(dot(normalize(world_normal), normalize(eye_world - world_pos)), 0.0);
    if (geometry == 1) gl_Position = model * view * projection * p;
    else if (geometry == 2) gl_Position = transpose(model) * transpose(view) * transpose(projection) * p;
    else if (geometry == 3) gl_Position = view * model * p;
    else if (geometry == 4) gl_Position = projection * model * p;
    else if (geometry == 5) gl_Position = projection * view * p;
    else gl_Position = projection * view * model * p;
}
