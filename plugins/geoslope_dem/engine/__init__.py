"""The DEM engine: contact lists (`contacts`), contact and wall forces (`forces`), the time
step (`integrate`), the model and its Python driver (`model`), the kernels' thread count
(`threads`) and packings by radius expansion (`packing`)."""
