"""Register map of the SART accelerator: GENERATED from rtl/sart/tarmac_sart_regs.rdl
by ``python -m tarmac.sart.regs_gen``; do not edit (tests/sart/test_sart_regs.py checks it)."""

# name: (offset, {field: (lsb, width, sw access, reset or None, singlepulse)})
REGISTERS = {
    'ID': (0x00, {
        'version': (0, 8, 'r', 2, False),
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
        'bev_err': (22, 4, 'r', None, False),
        'ego_err': (26, 4, 'r', None, False),
        'ipm_err': (30, 1, 'r', None, False),
        'morph_err': (31, 1, 'r', None, False),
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
    'IPM': (0x30, {
        'enable': (0, 1, 'rw', 0, False),
        'thresh': (8, 8, 'rw', 16, False),
        'fill_bev': (16, 8, 'rw', 0, False),
        'fill_ego': (24, 8, 'rw', 0, False),
    }),
    'IPM_NORM': (0x34, {
        'gain': (0, 10, 'rw', 256, False),
        'offset': (16, 9, 'rw', 0, False),
    }),
    'BEV_M00_LO': (0x38, {
        'value': (0, 32, 'rw', 268435456, False),
    }),
    'BEV_M00_HI': (0x3C, {
        'value': (0, 16, 'rw', 0, False),
    }),
    'BEV_M01_LO': (0x40, {
        'value': (0, 32, 'rw', 0, False),
    }),
    'BEV_M01_HI': (0x44, {
        'value': (0, 16, 'rw', 0, False),
    }),
    'BEV_M02_LO': (0x48, {
        'value': (0, 32, 'rw', 0, False),
    }),
    'BEV_M02_HI': (0x4C, {
        'value': (0, 16, 'rw', 0, False),
    }),
    'BEV_M10_LO': (0x50, {
        'value': (0, 32, 'rw', 0, False),
    }),
    'BEV_M10_HI': (0x54, {
        'value': (0, 16, 'rw', 0, False),
    }),
    'BEV_M11_LO': (0x58, {
        'value': (0, 32, 'rw', 268435456, False),
    }),
    'BEV_M11_HI': (0x5C, {
        'value': (0, 16, 'rw', 0, False),
    }),
    'BEV_M12_LO': (0x60, {
        'value': (0, 32, 'rw', 0, False),
    }),
    'BEV_M12_HI': (0x64, {
        'value': (0, 16, 'rw', 0, False),
    }),
    'BEV_M20_LO': (0x68, {
        'value': (0, 32, 'rw', 0, False),
    }),
    'BEV_M20_HI': (0x6C, {
        'value': (0, 8, 'rw', 0, False),
    }),
    'BEV_M21_LO': (0x70, {
        'value': (0, 32, 'rw', 0, False),
    }),
    'BEV_M21_HI': (0x74, {
        'value': (0, 8, 'rw', 0, False),
    }),
    'BEV_M22_LO': (0x78, {
        'value': (0, 32, 'rw', 0, False),
    }),
    'BEV_M22_HI': (0x7C, {
        'value': (0, 8, 'rw', 16, False),
    }),
    'EGO_M00_LO': (0x80, {
        'value': (0, 32, 'rw', 268435456, False),
    }),
    'EGO_M00_HI': (0x84, {
        'value': (0, 16, 'rw', 0, False),
    }),
    'EGO_M01_LO': (0x88, {
        'value': (0, 32, 'rw', 0, False),
    }),
    'EGO_M01_HI': (0x8C, {
        'value': (0, 16, 'rw', 0, False),
    }),
    'EGO_M02_LO': (0x90, {
        'value': (0, 32, 'rw', 0, False),
    }),
    'EGO_M02_HI': (0x94, {
        'value': (0, 16, 'rw', 0, False),
    }),
    'EGO_M10_LO': (0x98, {
        'value': (0, 32, 'rw', 0, False),
    }),
    'EGO_M10_HI': (0x9C, {
        'value': (0, 16, 'rw', 0, False),
    }),
    'EGO_M11_LO': (0xA0, {
        'value': (0, 32, 'rw', 268435456, False),
    }),
    'EGO_M11_HI': (0xA4, {
        'value': (0, 16, 'rw', 0, False),
    }),
    'EGO_M12_LO': (0xA8, {
        'value': (0, 32, 'rw', 0, False),
    }),
    'EGO_M12_HI': (0xAC, {
        'value': (0, 16, 'rw', 0, False),
    }),
    'EGO_M20_LO': (0xB0, {
        'value': (0, 32, 'rw', 0, False),
    }),
    'EGO_M20_HI': (0xB4, {
        'value': (0, 8, 'rw', 0, False),
    }),
    'EGO_M21_LO': (0xB8, {
        'value': (0, 32, 'rw', 0, False),
    }),
    'EGO_M21_HI': (0xBC, {
        'value': (0, 8, 'rw', 0, False),
    }),
    'EGO_M22_LO': (0xC0, {
        'value': (0, 32, 'rw', 0, False),
    }),
    'EGO_M22_HI': (0xC4, {
        'value': (0, 8, 'rw', 16, False),
    }),
}
SIZE = 0xC8
