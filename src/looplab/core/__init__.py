"""What every layer uses: the kernel mechanism, numpy's noise stream as kernels, JSON conversion."""
