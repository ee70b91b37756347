"""How a scene becomes fragments and a frame: geometry, clipping, raster, colour DDA, render."""
