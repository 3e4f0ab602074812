"""The scripts that time things, side by side with their anchors; run one as ``python -m benchmarks.<name>``."""
