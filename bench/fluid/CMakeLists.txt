# fluid benchmark sources
