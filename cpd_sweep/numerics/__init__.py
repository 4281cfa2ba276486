"""Physics-free numerical building blocks (njit): RK4 stages, delay history, accumulators."""
