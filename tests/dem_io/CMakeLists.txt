# DEM scene/output tests (issue 3) arrive here.
