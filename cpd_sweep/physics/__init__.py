"""Physical models as njit kernels: chain equations, bit-rock law, impact loads."""
