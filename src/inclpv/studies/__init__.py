"""Studies beyond one design: the measured incremental gain of a closed loop and the
disturbance sweep."""
