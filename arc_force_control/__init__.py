"""ARC motion and force tracking control on compliant surfaces (Yao & Tomizuka)."""

__version__ = '0.1.0'
