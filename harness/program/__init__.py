"""The student's program on GL: compile with line mapping, introspect inputs, give each a role,
render the suite's cases."""
