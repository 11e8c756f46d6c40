"""Figures and tables of designs, histories and studies (PNG/PDF, CSV/Markdown)."""
