"""The tests' FMI 3 importer: an instantiated FMU3Slave of an .fmu (fmpy), one way for every test file."""

from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave


def instantiate3(path, name="a", unzipped=None):
    """An instantiated FMI 3 co-simulation slave; ``unzipped`` shares one extracted binary between instances."""
    md = read_model_description(path)
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipped or extract(path),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)  # fmt: skip
    fmu.instantiate()
    return fmu
