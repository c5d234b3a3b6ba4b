"""A checkpoint with the ice's crushing damage healed: a numerical experiment, not a model.

    python3 validation/heal_checkpoint.py IN.bin OUT.bin

Copies an icemill checkpoint (format 19 or 20, `src/solve/checkpoint/mod.rs`, whose named
fields are alike) with every hex's equivalent plastic strain set to zero (`hexes.eps_p`
and, for the fully integrated element, `hexes.gauss_eps_p`), and the checksum
recomputed. Nothing else changes: the
stresses, positions, velocities, the ledger's books (the plastic work done so far stays
booked), the cohesive damage. The stress of a softened hex lies inside its softened
yield surface and so inside the intact one: the healed state is admissible, and the
resumed run crushes every hex from SPEC's sigma_Y again. Resumed from a checkpoint taken
at a blade pass's start, it measures what the damage the passes before left costs that
pass's loads (`docs/validation.md`, 2026-12-25, "The ice the pass before leaves damaged").

Prints the live hexes healed, their plastic strain's mean and maximum before.
"""

import os
import struct
import sys

import numpy as np

MAGICS = (b"ICEMILL-CKPT-19\n", b"ICEMILL-CKPT-20\n")
HEALED = ("hexes.eps_p", "hexes.gauss_eps_p")


def fnv1a(data):
    """FNV-1a, 64 bits, as `checkpoint::fingerprint`."""
    h = 0xCBF29CE484222325
    prime = 0x100000001B3
    mask = 0xFFFFFFFFFFFFFFFF
    for b in data:
        h = ((h ^ b) * prime) & mask
    return h


def main(src, dst):
    raw = bytearray(open(src, "rb").read())
    if not raw.startswith(MAGICS):
        sys.exit("%s: not a checkpoint of format 19 or 20 (magic %r)" % (src, bytes(raw[:16])))
    body, sum_ = raw[:-8], struct.unpack("<Q", raw[-8:])[0]
    if fnv1a(body) != sum_:
        sys.exit("%s: its checksum does not match its contents" % src)
    at = len(MAGICS[0]) + 8
    fields = {}
    while at < len(body):
        (n,) = struct.unpack_from("<H", body, at)
        name = body[at + 2 : at + 2 + n].decode()
        at += 2 + n
        count, width = struct.unpack_from("<QQ", body, at)
        at += 16
        fields[name] = (at, count, width)
        at += 8 * count * width
    if at != len(body):
        sys.exit("%s: its fields do not end where the checksum begins" % src)
    alive_at, count, _ = fields["hexes.alive"]
    alive = np.frombuffer(body, "<f8", count, alive_at) != 0.0
    for name in HEALED:
        if name not in fields:
            continue
        off, n, w = fields[name]
        eps = np.frombuffer(body, "<f8", n * w, off).reshape(n, w).copy()
        if name == "hexes.eps_p":
            before = eps[alive, 0]
            print(
                "%d live hexes, %d yielded; eps_p mean %.4g, max %.4g before"
                % (alive.sum(), (before > 0).sum(), before.mean(), before.max())
            )
        eps[:] = 0.0
        body[off : off + 8 * n * w] = eps.tobytes()
    out = bytes(body) + struct.pack("<Q", fnv1a(body))
    tmp = dst + ".tmp"
    with open(tmp, "wb") as f:
        f.write(out)
    os.replace(tmp, dst)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
