name: my-service
replicas: 3
image: nginx
