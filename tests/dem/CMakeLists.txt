# DEM engine tests arrive with the engine (issue 3).
