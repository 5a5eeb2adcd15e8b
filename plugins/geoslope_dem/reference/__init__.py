"""The DEM reference methods: the factor F at which the packing slides, by strength
reduction or gravity increase (`reduction`), and the failure surface it forms
(`failure_surface`)."""
