# DEM benchmark sources
