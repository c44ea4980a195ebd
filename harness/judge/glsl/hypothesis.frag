#version 330 core
// quantity: 0 world position, 1 view position, 2 object normal, 3 mat3(M) n, 4 (M (n,1)).xyz,
//           5 M^-T n unnormalized, 6 per-vertex Lambert (in .x)
in vec3 world_pos;
in vec3 view_pos;
in vec3 object_normal;
in vec3 model_normal;
in vec3 point_normal;
in vec3 world_normal;
in float vertex_lambert;
uniform int quantity;
out vec4 colour;

void main() {
    vec3 q = world_pos;
    if (quantity == 1) q = view_pos;
    else if (quantity == 2) q = object_normal;
    else if (quantity == 3) q = model_normal;
    else if (quantity == 4) q = point_normal;
    else if (quantity == 5) q = world_normal;
    else if (quantity == 6) q = vec3(vertex_lambert);
    colour = vec4(q, 1.0);
}
