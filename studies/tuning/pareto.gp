# Pareto front of the VI.A DF-MRAC tuning: tracking cost against total variation of u, one point
# per TV weight. gnuplot -e "dir='results/tuning'" studies/tuning/pareto.gp
if (!exists("dir")) dir = "results/tuning"
set datafile separator ","
set terminal pngcairo size 800,600 font "Sans,10" noenhanced
set output dir."/pareto.png"
set grid
set logscale y
set xlabel "total variation of u over 20 s"
set ylabel "int e^2 dt"
set title "VI.A DF-MRAC tuned for int e^2 dt + w TV(u): the front as w runs from 0 to 0.1"
plot dir."/pareto.csv" using "tv":"track" with linespoints pt 7 lw 2 title "best (gamma2, Omega1, tau) per w", \
     '' using "tv":"track":(sprintf("w=%s", strcol("tv_weight"))) with labels offset 3,0.7 notitle
