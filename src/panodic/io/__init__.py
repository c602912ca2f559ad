"""panodic.io: image files; calibration files, results and exports are added by their owners."""

import lazy_loader

# the names below are imported on first use, so that importing one module of the package
# does not load all the others (start-up of the command line)
__getattr__, __dir__, __all__ = lazy_loader.attach(
    __name__,
    submod_attrs={
        "images": ["read_image", "read_mask", "write_image"],
    },
)
