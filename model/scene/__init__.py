"""What is drawn: scene files, meshes, OBJ, bump maps and textures, camera and lights."""
