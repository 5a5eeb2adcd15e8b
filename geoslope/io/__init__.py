"""Files and pictures: the results file, output folders, VTK, figures, tables."""
