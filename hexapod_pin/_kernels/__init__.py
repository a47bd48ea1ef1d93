"""The compiled (numba) kernels: the tree state, the closed loop's stages, the batch, the homotopy, leg interference.

Plain arrays in, plain arrays out; no physics objects. The layer below everything with physics in it."""
