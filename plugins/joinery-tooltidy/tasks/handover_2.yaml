# Tool Tidy: hand the screwdriver and the hammer to the person; the cup stays where it lies.
domain: tooltidy
tools: [screwdriver, hammer, cup]
stow: []
handover: [screwdriver, hammer]
workbench: {centre: [0.45, -0.27], size: [0.40, 0.36]}
board: {centre: [0.45, 0.27], size: [0.40, 0.36]}
handover_zone: [0.60, 0.0, 0.35]
seed: 0
