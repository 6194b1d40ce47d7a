"""Pure-Python readers for the flip cache (no bpy import: testable with plain python3)."""
