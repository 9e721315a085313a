"""Controllers compared on the paper's cases with matched designs, and the disturbance sweep."""
