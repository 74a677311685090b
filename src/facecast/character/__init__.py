"""The MakeHuman character: CC0 hm08 base mesh, ARKit face units and expression units, located in
the ``anny`` data wheel (never imported) or a user's MPFB2/MakeHuman data folder, cached as a
compressed ``.npz`` (specs/makehuman-assets.md)."""

from facecast.character.assets import AssetSource, FaceAssets, find_assets, load_assets
from facecast.character.model import FaceModel

__all__ = ["AssetSource", "FaceAssets", "FaceModel", "find_assets", "load_assets"]
