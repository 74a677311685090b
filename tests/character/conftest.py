import pytest

from facecast.character.assets import AssetsMissing


@pytest.fixture(scope="session")
def model():
    from facecast.character import FaceModel

    try:
        return FaceModel.load()
    except AssetsMissing as e:
        pytest.skip(f"MakeHuman assets absent ({e})")
