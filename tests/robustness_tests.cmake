# Robustness tests
