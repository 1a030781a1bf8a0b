# DEM engine physics tests (issue 3) arrive here.
