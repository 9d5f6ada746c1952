"""Figures and videos (matplotlib, imageio). Never imported by the core."""
