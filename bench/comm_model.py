#!/usr/bin/env python3
"""The scene split's communication, modelled: MB each rank sends per frame for P ranks.

    bench/comm_model.py [--width 1920 --height 1080 --spp 1 --lights 2 --occlusion 16]

Two forms of the exact scene split (docs/scene-split.md):

dense (what cylcast-mpi does): every rank traces every ray against its share, and the
ranks combine the answers with collectives over the whole band. What a rank puts into
them for each pixel, with p camera passes (spp, plus the centre ray when spp > 1) and
r = lights + occlusion rays for each of the s colour samples:
    keys 8p (all-min) + the winner's t and normal 16p (all-or)
    + one bit a ray s*r/8 (all-or) + the owner's colour 12s (all-or).
A large all-reduce (reduce-scatter then all-gather, as Open MPI's ring does) sends
2 (P - 1) / P times that from each rank.

sparse (not built): each rank owns a box of space and 1/P of the pixels; a ray goes
only to the ranks whose boxes it crosses, k = min(P, 1.5 P^(1/3)) of them on average
(a straight line through a grid of P boxes), as a 28-byte query (origin, direction,
reach), and comes back as an 8-byte key (camera rays, then the winner's 16 bytes of t
and normal from its owner) or one bit (shadow and occlusion rays). The pixel is
shaded where it is owned, so no colour crosses.
"""
import argparse


def dense(pixels, p, s, r, ranks):
    put = pixels * (8 * p + 16 * p + s * r / 8 + 12 * s)
    return 2 * (ranks - 1) / ranks * put


def sparse(pixels, p, s, r, ranks):
    k = min(ranks, 1.5 * ranks ** (1 / 3))
    own = pixels / ranks
    camera = own * p * k * 28 + own * p * (k * 8 + 16)  # queries out, and the answers asked of this rank
    walks = own * s * r * k * (28 + 1 / 8)
    return (camera + walks) * (ranks - 1) / ranks


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--width", type=int, default=1920)
    parser.add_argument("--height", type=int, default=1080)
    parser.add_argument("--spp", type=int, default=1)
    parser.add_argument("--lights", type=int, default=2)
    parser.add_argument("--occlusion", type=int, default=16)
    args = parser.parse_args()
    pixels = args.width * args.height
    s = args.spp
    p = s + 1 if s > 1 else 1
    r = args.lights + args.occlusion
    per_pixel = 8 * p + 16 * p + s * r / 8 + 12 * s
    print(f"{args.width}x{args.height}, {s} spp, {args.lights} lights, {args.occlusion} occlusion rays: "
          f"{per_pixel:g} bytes a pixel into the dense form's collectives")
    ranks = [2, 4, 8, 64, 1024]
    print("| MB a rank and frame | " + " | ".join(f"P = {n}" for n in ranks) + " |")
    print("|---|" + "---|" * len(ranks))
    for name, model in (("dense (built)", dense), ("sparse (model)", sparse)):
        print(f"| {name} | " + " | ".join(f"{model(pixels, p, s, r, n) / 1e6:.1f}" for n in ranks) + " |")


if __name__ == "__main__":
    main()
