from lib import *
import imageio.v3 as iio
import sys
def save(path, a, vmax=None):
    a = np.asarray(a, float)
    if vmax is None:
        img = np.clip(1 - a, 0, 1)
    else:
        img = np.clip(0.5 + a / (2 * vmax), 0, 1)
    iio.imwrite(path, (img * 255).astype(np.uint8))
