"""The generated URDF (the 19 bodies of paper section 4 as an open tree, with its collision geometry)."""
