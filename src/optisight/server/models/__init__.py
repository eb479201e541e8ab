"""Transformers backends of the perception server (import lazily: they import torch)."""
