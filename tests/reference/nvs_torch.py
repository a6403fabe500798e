"""The 3D-NVS model in PyTorch, built from a model config (presets/*.json, the fields
trainer/model/config.hpp documents) exactly as trainer/model/ builds it, with the same
state_dict keys (encoder., nvs_net., decoder., merger., refiner.).

Used by make_model_reference.py (the reference of each Pix2Vox module and of the whole model)
and by bench/torch_train_step.py (the same training step timed in PyTorch). Pix2Vox's modules
follow hzxie/Pix2Vox models/*.py with TCONV_USE_BIAS = False and LEAKY_VALUE = 0.2, their
widths parameters as on the C++ side.
"""
import torch
import torch.nn as nn
import torch.nn.functional as F

BCE_EPS = 1e-7  # kernels::WeightedBce's clamp of r


def tconv_bn_relu(cin, cout):
    return nn.Sequential(nn.ConvTranspose3d(cin, cout, kernel_size=4, stride=2, padding=1, bias=False),
                         nn.BatchNorm3d(cout), nn.ReLU())


class Encoder(nn.Module):
    """A VGG-like trunk named as torchvision's vgg16_bn.features (per stage and channel entry a
    Conv2d 3x3 p1 (+ BatchNorm2d) + the stage's activation, MaxPool2d(2) after a pooled stage),
    then Pix2Vox-A's head layer1 .. layer3 to encoder_channels x 8 x 8."""

    def __init__(self, trunk):
        super().__init__()
        vgg, cin = [], 3
        for stage in trunk["stages"]:
            for c in stage["channels"]:
                vgg.append(nn.Conv2d(cin, c, kernel_size=3, padding=1))
                if stage["batch_norm"]:
                    vgg.append(nn.BatchNorm2d(c))
                vgg.append(nn.ELU() if stage["activation"] == "elu" else nn.ReLU())
                cin = c
            if stage["pool"]:
                vgg.append(nn.MaxPool2d(kernel_size=2))
        self.vgg = nn.Sequential(*vgg)
        h, pad, e = trunk["head_channels"], trunk["head_padding"], trunk["encoder_channels"]
        self.layer1 = nn.Sequential(nn.Conv2d(cin, h, kernel_size=3, padding=pad), nn.BatchNorm2d(h), nn.ELU())
        self.layer2 = nn.Sequential(nn.Conv2d(h, h, kernel_size=3, padding=pad), nn.BatchNorm2d(h), nn.ELU(),
                                    nn.MaxPool2d(kernel_size=trunk["head_pool"]))
        self.layer3 = nn.Sequential(nn.Conv2d(h, e, kernel_size=1), nn.BatchNorm2d(e), nn.ELU())

    def forward(self, x):
        return self.layer3(self.layer2(self.layer1(self.vgg(x))))


class NvsHead(nn.Module):
    """NVS-Net on the encoder's features of the base view: Conv2d 3x3 s2 p1 to channels x 4 x 4 +
    BN + ELU, flatten, Linear to hidden + ELU, Linear to one logit per view."""

    def __init__(self, cin, channels, hidden, views):
        super().__init__()
        self.layer1 = nn.Sequential(nn.Conv2d(cin, channels, kernel_size=3, stride=2, padding=1),
                                    nn.BatchNorm2d(channels), nn.ELU())
        self.layer2 = nn.Sequential(nn.Linear(channels * 16, hidden), nn.ELU())
        self.layer3 = nn.Sequential(nn.Linear(hidden, views))

    def forward(self, x):
        return self.layer3(self.layer2(self.layer1(x).flatten(1)))


class Decoder(nn.Module):
    """widths[0] channels at 2^3, one ConvTranspose3d k4 s2 p1 + BN + ReLU per further width
    (four of them: 2^3 -> 32^3), then ConvTranspose3d k1 + sigmoid: the coarse volume."""

    def __init__(self, widths):
        super().__init__()
        self.c0 = widths[0]
        for i in range(1, len(widths)):
            self.add_module(f"layer{i}", tconv_bn_relu(widths[i - 1], widths[i]))
        self.add_module(f"layer{len(widths)}", nn.Sequential(
            nn.ConvTranspose3d(widths[-1], 1, kernel_size=1, bias=False), nn.Sigmoid()))

    def forward(self, x):
        layers = list(self.children())
        v = x.view(-1, self.c0, 2, 2, 2)
        for layer in layers[:-1]:
            v = layer(v)
        coarse = layers[-1](v)
        return {"raw": torch.cat((v, coarse), dim=1), "coarse": coarse}


class MergerScores(nn.Module):
    """The merger's per-view score network: Conv3d k3 p1 + BN + LeakyReLU(0.2) per width."""

    def __init__(self, widths):
        super().__init__()
        for i in range(1, len(widths)):
            self.add_module(f"layer{i}", nn.Sequential(
                nn.Conv3d(widths[i - 1], widths[i], kernel_size=3, padding=1),
                nn.BatchNorm3d(widths[i]), nn.LeakyReLU(0.2)))

    def forward(self, raw):
        for layer in self.children():
            raw = layer(raw)
        return raw


def fuse(scores, coarse, pairs):
    """3D-NVS's fusion of view pairs (DESIGN.md section 5, Pix2Vox's merger on two views): per
    pair (b, c) of view indices, softmax of the two score maps across the views, weighted sum of
    the two coarse volumes, clamp to [0, 1]."""
    fused = []
    for b, c in pairs:
        w = torch.softmax(torch.stack((scores[b], scores[c])), dim=0)
        fused.append(torch.clamp(w[0] * coarse[b] + w[1] * coarse[c], min=0, max=1))
    return torch.stack(fused)


class Refiner(nn.Module):
    """Pix2Vox's refiner: widths (1, c1, c2, c3) down (Conv3d k4 p2 + BN + LeakyReLU(0.2) +
    MaxPool3d 2, 32^3 -> 4^3), Linear c3*4^3 -> hidden -> c3*4^3 (+ ReLU each), up with skips."""

    def __init__(self, widths, hidden, size=32):
        super().__init__()
        c = widths
        self.least = size // 8
        self.flat = c[3] * self.least ** 3
        down = lambda a, b: nn.Sequential(nn.Conv3d(a, b, kernel_size=4, padding=2), nn.BatchNorm3d(b),
                                          nn.LeakyReLU(0.2), nn.MaxPool3d(kernel_size=2))
        self.layer1, self.layer2, self.layer3 = down(c[0], c[1]), down(c[1], c[2]), down(c[2], c[3])
        self.layer4 = nn.Sequential(nn.Linear(self.flat, hidden), nn.ReLU())
        self.layer5 = nn.Sequential(nn.Linear(hidden, self.flat), nn.ReLU())
        self.layer6 = tconv_bn_relu(c[3], c[2])
        self.layer7 = tconv_bn_relu(c[2], c[1])
        self.layer8 = nn.Sequential(nn.ConvTranspose3d(c[1], c[0], kernel_size=4, stride=2, padding=1, bias=False),
                                    nn.Sigmoid())

    def forward(self, v32l):
        v16l = self.layer1(v32l)
        v8l = self.layer2(v16l)
        v4l = self.layer3(v8l)
        f = self.layer5(self.layer4(v4l.view(-1, self.flat)))
        v4r = v4l + f.view(v4l.shape)
        v8r = v8l + self.layer6(v4r)
        v16r = v16l + self.layer7(v8r)
        return {"out": (v32l + self.layer8(v16r)) * 0.5}


class NvsModel(nn.Module):
    """trainer/model/nvs_model.hpp in PyTorch: every view of every sample through the encoder
    and decoder in one batch, NVS-Net on each sample's base view (3d-nvs mode), the score net
    once per view, the fusion of every pair (base, candidate) and the refiner on all of them.
    forward(images B x V x 3 x H x W, base) gives p (B x V) and the reconstructions
    (B V) x 1 x D^3, pair b V + i. In pix2vox mode V = 2, base 0 and p the fixed (0, 1)."""

    def __init__(self, config):
        super().__init__()
        if config["voxel_dim"] != 32 or len(config["decoder"]["channels"]) != 4 or len(config["refiner"]["channels"]) != 3:
            raise ValueError("the decoder's four up-samplings and the refiner's three stages make 32^3 volumes")
        trunk = config["trunk"]
        self.nvs = config["mode"] == "3d-nvs"
        self.views = config["views"] if self.nvs else 2
        e = trunk["encoder_channels"]
        self.encoder = Encoder(trunk)
        for m in list(self.encoder.vgg)[:config["training"]["frozen_trunk_layers"]]:
            m.requires_grad_(False)
        if self.nvs:
            head = config["nvs_head"]
            self.nvs_net = NvsHead(e, head["channels"], head["fc_hidden"], self.views)
        decoder = config["decoder"]["channels"]
        self.decoder = Decoder([e * 8] + decoder)
        self.merger = MergerScores([decoder[-1] + 1] + config["fusion"]["channels"])
        self.refiner = Refiner([1] + config["refiner"]["channels"], config["refiner"]["fc_hidden"])

    def forward(self, images, base):
        B, V = images.shape[:2]
        features = self.encoder(images.flatten(0, 1))
        if self.nvs:
            p = torch.softmax(self.nvs_net(features[[b * V + base[b] for b in range(B)]]), dim=1)
        else:
            p = torch.tensor([[0.0, 1.0]]).repeat(B, 1)
        d = self.decoder(features)
        scores = self.merger(d["raw"])
        pairs = [(b * V + base[b], b * V + i) for b in range(B) for i in range(V)]
        return p, self.refiner(fuse(scores, d["coarse"], pairs))["out"]


def weighted_bce(p, v, voxels):
    """The 3D-NVS loss (kernels::WeightedBce): r = sum_i p_i v_i clamped to [eps, 1 - eps], mean BCE(r, t)."""
    B, V = p.shape
    r = torch.einsum("bk,bkn->bn", p, v.reshape(B, V, -1)).clamp(BCE_EPS, 1 - BCE_EPS)
    return F.binary_cross_entropy(r, voxels)


def pix2vox_init(model):
    """Pix2Vox's initialisation (DESIGN.md section 5; trainer/model's Init): Kaiming-normal
    convolutions with zero bias, batch norm weight 1 bias 0, Linear N(0, 0.01) with zero bias."""
    for m in model.modules():
        if isinstance(m, (nn.Conv2d, nn.Conv3d, nn.ConvTranspose3d)):
            nn.init.kaiming_normal_(m.weight)
            if m.bias is not None:
                nn.init.zeros_(m.bias)
        elif isinstance(m, (nn.BatchNorm2d, nn.BatchNorm3d)):
            nn.init.ones_(m.weight)
            nn.init.zeros_(m.bias)
        elif isinstance(m, nn.Linear):
            nn.init.normal_(m.weight, 0, 0.01)
            nn.init.zeros_(m.bias)
