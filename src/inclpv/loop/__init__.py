"""The closed loop: plant and realized controller as one system, simulated (continuous or
sampled-data), its run metrics, and the loop's parts as python-control systems."""
