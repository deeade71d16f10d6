"""The body model: skeleton templates (Table I's bone parameters B), their files (TOML,
ASF), forward kinematics, and the flat arrays the compiled kernels read."""
