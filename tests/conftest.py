import pytest
import torch

torch.set_num_threads(1)


@pytest.fixture(scope="session")
def tiny_model_path(tmp_path_factory):
    """Path of a saved tiny model (see tests.helpers.tiny_model)."""
    from tests.helpers import tiny_model

    return tiny_model().save(tmp_path_factory.mktemp("tiny_model") / "model.pt")
