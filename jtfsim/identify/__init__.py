"""Identification of a joint from its logs: checked logs, Welch H1 spectra, a weighted least-squares fit
of the sampled joint model with intervals, the identified scenario and a time-domain check
(`jtfsim identify`); the excitation to log them with (`jtfsim excitation`)."""
