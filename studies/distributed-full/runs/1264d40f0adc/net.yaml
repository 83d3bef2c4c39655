name: ideal
description: every message delivered once, one tick after it was sent
seed: 0
links: []
