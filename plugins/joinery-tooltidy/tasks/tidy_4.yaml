# Tool Tidy: four tools lie on the workbench; put every one back in its pocket of the shadow board.
domain: tooltidy
tools: [screwdriver, hammer, spoon, brush]
stow: all
handover: []
workbench: {centre: [0.45, -0.27], size: [0.40, 0.36]}   # m, world frame (the Panda's base at the origin)
board: {centre: [0.45, 0.27], size: [0.40, 0.36]}       # the shadow board (a tray), one pocket per tool
handover_zone: [0.60, 0.0, 0.35]
seed: 0
