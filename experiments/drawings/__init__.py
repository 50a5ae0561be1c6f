"""Enclosures drawn as CAD drawings (DXF), and the script that draws them."""
