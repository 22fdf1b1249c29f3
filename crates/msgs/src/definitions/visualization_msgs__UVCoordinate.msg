# Texture coordinates of a mesh vertex.
float32 u
float32 v
