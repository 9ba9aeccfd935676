"""Register map of the SART accelerator: GENERATED from rtl/sart/tarmac_sart_regs.rdl
by ``python -m tarmac.sart.regs_gen``; do not edit (tests/sart/test_sart_regs.py checks it)."""

# name: (offset, {field: (lsb, width, sw access, reset or None, singlepulse)})
REGISTERS = {
    'ID': (0x00, {
        'version': (0, 8, 'r', 1, False),
        'magic': (8, 24, 'r', 5456210, False),
    }),
    'CTRL': (0x04, {
        'err_clear': (0, 1, 'rw', 0, True),
    }),
    'FRAME': (0x08, {
        'width': (0, 16, 'rw', 256, False),
        'height': (16, 16, 'rw', 192, False),
    }),
    'CLAHE': (0x0C, {
        'clip': (0, 16, 'rw', 8320, False),
        'smooth': (16, 3, 'rw', 0, False),
        'flat_bins': (20, 11, 'rw', 4, False),
    }),
    'FILL_IR': (0x10, {
        'fill': (0, 8, 'rw', 0, False),
    }),
    'FILL_VIS': (0x14, {
        'fill': (0, 24, 'rw', 0, False),
    }),
    'FUSION': (0x18, {
        'mode': (0, 2, 'rw', 3, False),
        'weight': (4, 9, 'rw', 128, False),
        'k4': (16, 4, 'rw', 8, False),
    }),
    'HARRIS': (0x1C, {
        'threshold': (0, 32, 'rw', 2147483648, False),
    }),
    'STATUS': (0x20, {
        'err': (0, 16, 'r', None, False),
        'clahe_busy': (16, 1, 'r', None, False),
        'lut_valid': (17, 1, 'r', None, False),
        'vis_cut': (18, 1, 'r', None, False),
        'sobel_err': (19, 1, 'r', None, False),
        'search_err': (20, 1, 'r', None, False),
        'search_busy': (21, 1, 'r', None, False),
    }),
    'FRAMES': (0x24, {
        'frames_in': (0, 16, 'r', None, False),
        'frames_out': (16, 16, 'r', None, False),
    }),
    'POINTS': (0x28, {
        'sent': (0, 16, 'r', None, False),
        'dropped': (16, 16, 'r', None, False),
    }),
    'SOBEL': (0x2C, {
        'threshold': (0, 8, 'rw', 96, False),
    }),
}
SIZE = 0x30
