"""The paper's experiments in simulation: spectral estimation from logs (Welch H1, coherence,
first-order-plus-delay fits), the reproduction of §5 and its report."""
