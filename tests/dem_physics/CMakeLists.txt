# DEM physics tests of a second author (analytic targets) arrive here; tests/dem holds the engine suite.
