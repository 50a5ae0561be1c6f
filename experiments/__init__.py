"""Experiment scripts: each a settings dataclass, a main(argv) and outputs under results/."""
