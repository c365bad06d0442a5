"""Geyer & Herr (2010) reflex controller and its parameter sets (``controllers/params``)."""
