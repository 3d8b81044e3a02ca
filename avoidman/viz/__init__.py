"""Views of robots and their ellipsoids: the live meshcat viewer and matplotlib figures."""
