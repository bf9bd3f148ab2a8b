"""Live mode (``cocarry live``): a person takes the simulated human partner's place."""
