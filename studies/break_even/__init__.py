"""Where learning overtakes the model: every model-based tracker and a residual trained across the
plant's mismatch axes, scored along each axis on held-out tracking references, and the axis value
where the learned policy becomes the better one."""
