"""Offline tools of the laser leg detector: reading bags, training, evaluation, benchmark."""
