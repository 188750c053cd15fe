"""Pictures: time plots of runs, the 3D whirlybird and its animations (matplotlib, Agg for files)."""
