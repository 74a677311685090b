"""The built-in demo material and the demo pipeline (DESIGN.md §6)."""
