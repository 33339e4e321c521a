"""PNG decoding (8- and 16-bit, not interlaced, every filter type) without an image library,
and the two kinds fsdvln writes: RGB frames and millimetre depth."""

import struct
import zlib

import numpy as np

from ._base import _read_bytes

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_PNG_CHANNELS = {0: 1, 2: 3, 4: 2, 6: 4}
_PNG_COLOURS = {0: "grey", 2: "RGB", 3: "palette", 4: "grey+alpha", 6: "RGBA"}


def _unfilter_average(line, prev, bpp):
    cur = bytearray(line.tobytes())
    up = prev.tobytes()
    for i in range(len(cur)):
        left = cur[i - bpp] if i >= bpp else 0
        cur[i] = (cur[i] + ((left + up[i]) >> 1)) & 0xFF
    return np.frombuffer(bytes(cur), np.uint8)


def _unfilter_paeth(line, prev, bpp):
    cur = bytearray(line.tobytes())
    up = prev.tobytes()
    for i in range(len(cur)):
        a = cur[i - bpp] if i >= bpp else 0
        b = up[i]
        c = up[i - bpp] if i >= bpp else 0
        p = a + b - c
        pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
        cur[i] = (cur[i] + (a if pa <= pb and pa <= pc else (b if pb <= pc else c))) & 0xFF
    return np.frombuffer(bytes(cur), np.uint8)


def _check_ihdr(ihdr, label):
    width, height, depth, colour, compression, filter_method, interlace = ihdr
    if colour not in _PNG_CHANNELS or depth not in (8, 16):
        raise ValueError("%s: unsupported PNG: %d-bit %s (the reader takes 8- and 16-bit grey, "
                         "grey+alpha, RGB and RGBA)" % (label, depth, _PNG_COLOURS.get(
                             colour, "colour type %d" % colour)))
    if interlace:
        raise ValueError(label + ": unsupported PNG: interlaced (Adam7); fsdvln writes none")
    if compression or filter_method or not width or not height:
        raise ValueError("%s: corrupt PNG: IHDR %dx%d, compression %d, filter method %d" % (
            label, width, height, compression, filter_method))


def _decode_png(data, label):
    """(array, bit depth, colour type) of a non-interlaced 8- or 16-bit PNG."""
    if data[:8] != _PNG_SIGNATURE:
        raise ValueError(label + ": expected a PNG file, got " +
                         ("an empty file" if not data else "other bytes"))
    pos, ihdr, idat = 8, None, []
    while True:
        if pos + 8 > len(data):
            raise ValueError("%s: truncated PNG: it ends at byte %d without an IEND chunk" % (
                label, len(data)))
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        name = kind.decode("latin-1")
        end = pos + 12 + length
        if end > len(data):
            raise ValueError("%s: truncated PNG: chunk %s at byte %d needs %d bytes, the file has"
                             " %d" % (label, name, pos, length + 12, len(data) - pos))
        body = data[pos + 8:pos + 8 + length]
        if zlib.crc32(kind + body) != struct.unpack(">I", data[end - 4:end])[0]:
            raise ValueError("%s: corrupt PNG: chunk %s at byte %d fails its CRC" % (label, name,
                                                                                     pos))
        if ihdr is None and kind != b"IHDR":
            raise ValueError("%s: corrupt PNG: expected IHDR first, got %s" % (label, name))
        if kind == b"IHDR":
            if length != 13:
                raise ValueError("%s: corrupt PNG: IHDR of %d bytes, expected 13" % (label, length))
            ihdr = struct.unpack(">IIBBBBB", body)
            _check_ihdr(ihdr, label)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
        elif not kind[0] & 0x20 and kind != b"PLTE":
            # An unknown critical chunk changes the pixels; PLTE is only a suggestion in RGB.
            raise ValueError("%s: unsupported PNG: critical chunk %s" % (label, name))
        pos = end
    width, height, depth, colour = ihdr[:4]
    channels = _PNG_CHANNELS[colour]
    bpp = channels * depth // 8
    stride = width * bpp
    expected = height * (stride + 1)
    inflater = zlib.decompressobj()
    try:
        raw = inflater.decompress(b"".join(idat), expected)
    except zlib.error as e:
        raise ValueError("%s: corrupt PNG: the image data does not inflate (%s)" % (label, e)
                         ) from None
    if len(raw) != expected:
        raise ValueError("%s: corrupt PNG: the image data holds %d bytes, a %dx%d image needs %d"
                         % (label, len(raw), width, height, expected))
    rows = np.frombuffer(raw, np.uint8).reshape(height, stride + 1)
    out = np.empty((height, stride), np.uint8)
    prev = np.zeros(stride, np.uint8)
    for r in range(height):
        filter_type, line = rows[r, 0], rows[r, 1:]
        if filter_type == 0:
            out[r] = line
        elif filter_type == 1:  # Sub: a running sum along the row, per byte of the pixel
            out[r] = np.cumsum(line.reshape(width, bpp), axis=0, dtype=np.uint8).reshape(stride)
        elif filter_type == 2:
            out[r] = line + prev
        elif filter_type == 3:
            out[r] = _unfilter_average(line, prev, bpp)
        elif filter_type == 4:
            out[r] = _unfilter_paeth(line, prev, bpp)
        else:
            raise ValueError("%s: corrupt PNG: row %d has filter type %d, expected 0 to 4" % (
                label, r, filter_type))
        prev = out[r]
    image = out if depth == 8 else out.view(">u2").astype(np.uint16)
    image = image.reshape(height, width, channels)
    return (image[:, :, 0] if channels == 1 else image), depth, colour


def load_png(path):
    """A PNG image (8- or 16-bit grey, grey+alpha, RGB or RGBA; not interlaced; every filter
    type): (H, W) for grey, else (H, W, C) with C = 2, 3 or 4; uint8 or uint16 as the file's
    bit depth; row 0 at the top; channels in the file's order (RGB)."""
    label, data = _read_bytes(path)
    return _decode_png(data, label)[0]


def load_frame(path):
    """An RGB frame (frames/NNNN.png, depth/NNNN.png, topdown.png, montage.png, `world render
    --out`): (H, W, 3) uint8 RGB. Raises ValueError for a PNG that is not 8-bit RGB."""
    label, data = _read_bytes(path)
    image, depth, colour = _decode_png(data, label)
    if depth != 8 or colour != 2:
        raise ValueError("%s: expected an 8-bit RGB PNG, got %d-bit %s" % (
            label, depth, _PNG_COLOURS[colour]))
    return image


def load_depth(path, far=None):
    """A millimetre depth image (depth_mm/NNNN.png, `world render --depth-mm`): (H, W) float32
    metres along the optical axis. The file clamps at 65535 mm, so 65.535 stands for "65.535 m
    or farther" (max_range included); with `far` (e.g. np.inf or the camera's max_range) those
    pixels read `far` instead. Raises ValueError for a PNG that is not 16-bit grey."""
    label, data = _read_bytes(path)
    image, depth, colour = _decode_png(data, label)
    if depth != 16 or colour != 0:
        raise ValueError("%s: expected a 16-bit grey PNG (millimetres), got %d-bit %s" % (
            label, depth, _PNG_COLOURS[colour]))
    metres = image.astype(np.float32) / np.float32(1000)
    if far is not None:
        metres[image == 65535] = far
    return metres
