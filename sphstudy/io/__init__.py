"""Files from and for other tools: SPHINX deck import, atomic writes."""
