# Tool Tidy: five tools; stow the spoon, the brush and the cup, hand the screwdriver and the hammer over.
domain: tooltidy
tools: [screwdriver, hammer, spoon, brush, cup]
stow: [spoon, brush, cup]
handover: [screwdriver, hammer]
workbench: {centre: [0.45, -0.27], size: [0.40, 0.36]}
board: {centre: [0.41, 0.27], size: [0.44, 0.40]}       # larger: five pockets
handover_zone: [0.60, 0.0, 0.35]
seed: 0
