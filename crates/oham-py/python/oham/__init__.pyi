from ._oham import (
    ComputationError as ComputationError,
    Event as Event,
    Fit as Fit,
    IdentifyReport as IdentifyReport,
    InputError as InputError,
    Model as Model,
    Piece as Piece,
    Simulation as Simulation,
    __version__ as __version__,
    fit as fit,
    identify as identify,
    simulate as simulate,
)

__all__: list[str]
