"""The comparison table of the docs: `puma-gym compare` with its defaults, every registered policy on every
task, nominal and with the joint friction."""
