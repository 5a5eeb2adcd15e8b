"""Weight models: the paper's (E1, E2 before and after the bond breaks, E3) and Mohr–Coulomb."""
