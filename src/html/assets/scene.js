// rollgen 3-D viewer (placeholder; replaced by the scene module).
