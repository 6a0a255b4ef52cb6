"""The papers' equations as MathML, keyed ``eqN`` for the lesson templates.

WIND: in 't Veld et al., III.A, eq. (1), (4), (6)-(16). MASS: Sun et al., eq. (13)-(28), (38)-(40).
"""

from __future__ import annotations

from viz_app.tabs.learn.lessons.mathml import (
    frac,
    hat,
    math,
    matrix,
    mi,
    mn,
    mo,
    mtext,
    paren,
    row,
    sqrt,
    sub,
    subsup,
    sup,
    vec,
)

_k = paren(mi("k"))
_kk1 = paren(row(mi("k"), mo("|"), mi("k"), mo("−"), mn(1)))
_kk = paren(row(mi("k"), mo("|"), mi("k")))
_k1k1 = paren(row(mi("k"), mo("−"), mn(1), mo("|"), mi("k"), mo("−"), mn(1)))
_km1 = paren(row(mi("k"), mo("−"), mn(1)))


def _x_hat(arg: str) -> str:
    return row(hat(mi("x")), arg)


WIND_EQUATIONS: dict[str, str] = {
    "eq1": math(mi("V"), mo("="), sub(mi("V"), mn(0)),
                sup(paren(frac(mi("h"), sub(mi("h"), mn(0)))), mi("p")), block=True, label="(1)"),
    "eq4": math(_x_hat(_kk1), mo("="),
                sup(matrix([[sub(mi("v"), mtext(f"{h} ft")) for h in (0, 500, 1000, "…", 10000)]],
                           ("(", ")")), mi("T")), block=True, label="(4)"),
    "eq6": math(row(mi("C"), _k), mo("="),
                matrix([[subsup(mi("c"), mi("j"), mn(h)) for h in ("0", "05", "10", "15")]
                        + [mo("…")]], ("(", ")")),
                mtext(" one row per report j"), block=True, label="(6)"),
    "eq7": math(row(mi("C"), _k), mo("="),
                matrix([[mn(0), mn(0), mn(0), mn(0.6), mn(0.4), mo("…"), mn(0)]], ("(", ")")),
                block=True, label="(7)"),
    "eq8": math(row(hat(mi("y")), _kk1), mo("="), row(mi("C"), _k), _x_hat(_kk1), label="(8)"),
    "eq9": math(row(mi("e"), _k), mo("="), row(mi("y"), _k), mo("−"),
                row(hat(mi("y")), _kk1), label="(9)"),
    "eq10": math(sub(mi("R"), mi("jj")), _k, mo("="), sub(mi("R"), mtext("alt")), mo("+"),
                 mi("α"), mo("·"), sub(mi("d"), mi("j")), _k, block=True, label="(10)"),
    "eq12": math(row(mi("P"), _kk1), mo("="), row(mi("P"), _k1k1), mo("+"),
                 row(mi("Q"), _km1), block=True, label="(12)"),
    "eq13": math(row(mi("S"), _k), mo("="), mi("C"), row(mi("P"), _kk1), sup(mi("C"), mi("T")),
                 mo("+"), row(mi("R"), _k), block=True, label="(13)"),
    "eq14": math(row(mi("K"), _k), mo("="), row(mi("P"), _kk1), sup(mi("C"), mi("T")),
                 sup(row(mi("S"), _k), row(mo("−"), mn(1))), block=True, label="(14)"),
    "eq15": math(_x_hat(_kk), mo("="), _x_hat(_kk1), mo("+"), row(mi("K"), _k),
                 row(mi("e"), _k), block=True, label="(15)"),
    "eq16": math(row(mi("P"), _kk), mo("="),
                 paren(row(mi("I"), mo("−"), mi("K"), _k, mi("C"), _k)),
                 row(mi("P"), _kk1), block=True, label="(16)"),
}

_t = mi("t")
_t1 = row(mi("t"), mo("−"), mn(1))


def _s(sym: str, idx: str) -> str:
    return sub(mi(sym), idx)


MASS_EQUATIONS: dict[str, str] = {
    "eq13": math(_s("m", _t), mo("="), _s("m", _t1), label="(13)"),
    "eq14": math(_s("η", _t), mo("="), _s("η", _t1), label="(14)"),
    "eq15": math(sub(vec(mi("s")), _t), mo("="), sub(vec(mi("s")), _t1), mo("+"),
                 paren(row(sub(vec(mi("v")), row(mi("a"), mo(","), _t1)), mo("+"),
                           sub(vec(mi("v")), row(mi("w"), mo(","), _t1)))),
                 mi("dt"), label="(15)"),
    "eq16": math(_s("z", _t), mo("="), _s("z", _t1), mo("+"),
                 sub(mi("v"), row(mi("z"), mo(","), _t1)), mi("dt"), label="(16)"),
    "eq17": math(sub(vec(mi("v")), row(mi("a"), mo(","), _t)), mo("="),
                 sub(vec(mi("v")), row(mi("a"), mo(","), _t1)), mo("+"),
                 sub(vec(mi("a")), _t1), mi("dt"), label="(17)"),
    "eq18": math(sub(mi("v"), row(mi("z"), mo(","), _t)), mo("="), _s("α", mi("vz")),
                 sub(mi("v"), row(mi("z"), mo(","), _t1)), mo("+"), _s("ε", mi("vz")),
                 label="(18)"),
    "eq19": math(sub(vec(mi("v")), mi("w")), mo("="), _s("α", mi("w")),
                 sub(vec(mi("v")), mi("w")), mo("+"), sub(vec(mi("ε")), mi("w")), label="(19)"),
    "eq21": math(_s("a", _t), mo("="), frac(mn(1), mi("m")),
                 paren(row(_s("η", _t), _s("T", _t), mo("−"), _s("D", _t))), mo("−"), mi("g"),
                 frac(sub(mi("v"), row(mi("z"), mo(","), _t)), _s("v", _t)),
                 block=True, label="(21)"),
    "eq24": math(_s("D", _t), mo("="), frac(mn(1), mn(2)), mi("ρ"), subsup(mi("v"), _t, mn(2)),
                 mi("S"), paren(row(_s("C", mi("d0")), mo("+"), mi("k"),
                                    sup(paren(frac(_s("L", _t),
                                                   row(frac(mn(1), mn(2)), mi("ρ"),
                                                       subsup(mi("v"), _t, mn(2)), mi("S")))),
                                        mn(2))), "[", "]"), label="(24)"),
    "eq25": math(_s("L", _t), mo("="), _s("m", _t), mi("g"), label="(25)"),
    "eq26": math(_s("v", _t), mo("="),
                 sqrt(row(subsup(mi("v"), row(mi("a"), mo(","), _t), mn(2)), mo("+"),
                          subsup(mi("v"), row(mi("z"), mo(","), _t), mn(2)))), label="(26)"),
    "eq27": math(mi("η"), mo("∈"), paren(row(_s("η", mtext("min")), mo(","), mn(1)), "[", "]"),
                 mo(","), _s("η", mtext("min")), mo("="), mn(1), mo("−"), mn(0.2), mo("·"),
                 frac(row(_s("m", mtext("max")), mo("−"), mi("m")),
                      row(_s("m", mtext("max")), mo("−"), _s("m", mtext("min")))),
                 block=True, label="(27)"),
    "eq38": math(_s("Σ", mi("n")), mo("="), mi("diag", normal=True),
                 paren(row(subsup(mi("σ"), mi("x"), mn(2)), mo(","),
                           subsup(mi("σ"), mi("y"), mn(2)), mo(","),
                           subsup(mi("σ"), mi("z"), mn(2)), mo(","),
                           subsup(mi("σ"), mi("vg"), mn(2)), mo(","),
                           subsup(mi("σ"), mi("vg"), mn(2)), mo(","),
                           subsup(mi("σ"), mi("vz"), mn(2)), mo(","),
                           subsup(mi("σ"), mi("vw"), mn(2)), mo(","),
                           subsup(mi("σ"), mi("vw"), mn(2)))),
                 block=True, label="(38)"),
    "eq39": math(sup(mi("w"), mi("i")), mo("∝"), mi("exp", normal=True),
                 paren(row(mo("−"), frac(mn(1), mn(2)),
                           sup(paren(row(_s("y", _t), mo("−"), mi("h"),
                                         paren(subsup(mi("x"), _t, mi("i")))), "[", "]"),
                               mi("T")),
                           sup(mi("Σ"), row(mo("−"), mn(1))),
                           paren(row(_s("y", _t), mo("−"), mi("h"),
                                     paren(subsup(mi("x"), _t, mi("i")))), "[", "]"))),
                 block=True, label="(39)"),
    "eq40": math(_s("k", mi("m")), mo("∼"), mi("𝒩"),
                 paren(row(mn(0), mo(","), subsup(mi("σ"), row(mi("k"), mo(","), mi("m")), mn(2)))),
                 mo(","), _s("k", mi("η")), mo("∼"), mi("𝒩"),
                 paren(row(mn(0), mo(","), subsup(mi("σ"), row(mi("k"), mo(","), mi("η")), mn(2)))),
                 mo(","), _s("k", mi("ψ")), mo("∼"), mi("𝒩"),
                 paren(row(mn(0), mo(","), subsup(mi("σ"), row(mi("k"), mo(","), mi("ψ")), mn(2)))),
                 block=True, label="(40)"),
}

# a fragment (no <math>): the effective sample size 1/Σw²
ESS = row(mi("ESS", normal=True), mo("="),
          frac(mn(1), row(mo("∑"), subsup(mi("w"), mi("i"), mn(2)))))
