# Physically corrected variant: the same vehicle as as_published with the three quirks of docs/model.md
# §5/§4.2/§6.1 removed. Only the differences are listed; everything else comes from the base file.
frame: authors_y_up
variant: corrected
base: as_published.yaml
description: "180 kg (each grouser counted once), geometric roller and element inertias"

rolling_bodies:
  inertia_convention: geometric
track:
  inertia_convention: geometric
  grousers:
    split_mass: by_length                           # a split grouser's mass is shared by the pieces in proportion to their length
