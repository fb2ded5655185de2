from ._oham import (
    ComputationError as ComputationError,
    Event as Event,
    Fit as Fit,
    Harmonic as Harmonic,
    IdentifyReport as IdentifyReport,
    InputError as InputError,
    Measurement as Measurement,
    Model as Model,
    Piece as Piece,
    Response as Response,
    Simulation as Simulation,
    __version__ as __version__,
    fit as fit,
    identify as identify,
    response as response,
    simulate as simulate,
)

__all__: list[str]
